# Timing statistics of a 1 kHz loop over the last reporting window.
std_msgs/Header header
string loop                # which loop ("plant", "controller")
float64 target_period      # s
uint64 cycles              # cycles in the window
uint64 late_cycles         # cycles whose period exceeded 1.5 x target
float64 period_mean        # s
float64 period_p50         # s
float64 period_p99         # s
float64 period_max         # s
float64 jitter_std         # standard deviation of the period, s
uint64 missed_commands     # plant: steps without a fresh command (valves closed), since the start
uint64 late_commands       # plant (realtime): steps integrated with an older command than the
                           # one due (it had not arrived in time), since the start
