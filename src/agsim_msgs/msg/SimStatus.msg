# The simulator's heartbeat (/sim/status): published on a WALL-clock timer in every state, so a paused
# simulation (no /clock, no /joint_states) is still seen to be alive.
string RUNNING=running
string PAUSED=paused
string STEPPING=stepping
Header header                 # stamp: WALL time of publication (not sim time)
string state                  # RUNNING, PAUSED or STEPPING (a ~step request in progress)
time sim_time                 # the simulation's clock
uint64 steps                  # physics steps taken since start
float64 real_time_factor      # measured sim-time / wall-time rate over the last period (0 when paused)
float64 target_real_time_factor  # the configured rate (0: as fast as possible)
