# The referee's view of the current episode (published latched: transient local, depth 1).

uint8 STATE_IDLE=0
uint8 STATE_RUNNING=1
uint8 STATE_ENDED=2

uint8 OUTCOME_NONE=0
uint8 OUTCOME_GOAL=1
uint8 OUTCOME_CAPTURED_BY_DEFENSE=2
uint8 OUTCOME_OUT_OF_BOUNDS=3
uint8 OUTCOME_OUT_OF_TIME=4

std_msgs/Header header
uint32 episode_id
uint8 state                 # one of STATE_*
uint8 outcome               # one of OUTCOME_*; OUTCOME_NONE unless state is STATE_ENDED
bool near_miss              # the ball was kicked towards the goal but passed near a post or
                            # stopped before the goal line (paper section 5.1.3)
uint32 decisions            # decision points so far in this episode
float32 duration            # episode time so far [s], simulation time

# Why the episode ended (added after the first bags; bags/README.md: those still read).
uint8 END_NONE=0            # not ended (state IDLE or RUNNING)
uint8 END_RULES=1           # the HFO rules decided the outcome (the referee's judgement)
uint8 END_WATCHDOG=2        # the watchdog ended it: no sim-time progress; outcome OUT_OF_TIME
uint8 END_VOID=3            # voided by a restart (sim or referee): outcome NONE, played again
uint8 end_reason            # one of END_*
string reason               # why, for people, one line ("" for END_NONE and END_RULES)
