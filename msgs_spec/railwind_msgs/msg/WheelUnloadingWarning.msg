# An operator warning for one train at one site, with the recommended speed restriction.

std_msgs/Header header                # stamp: when the warning was decided

string site_id
string train_id

uint8 NORMAL = 0                      # no restriction
uint8 ADVISORY = 1                    # ratio approaching the limit: watch
uint8 RESTRICT = 2                    # run at or below recommended_speed_limit_mps
uint8 STOP = 3                        # do not enter the site
uint8 level

float64 predicted_ratio               # wheel unloading ratio the decision was based on
float64 limit_ratio                   # the limit D_lim of the policy
float64 recommended_speed_limit_mps   # highest speed keeping the ratio below the limit [m/s]; +inf: none; 0: stop

string reason                         # human-readable reason for the level
bool fail_safe                        # true when the level was forced by missing or invalid wind data
string policy                         # name of the warning policy that decided

# Train lifecycle and hold (railwind_ros/lifecycle.py). All stamps are data time, like header.stamp.
bool cleared                          # final alert of this train at this site: it has passed; nothing follows
bool resend                           # true: repeats the train's warning in force unchanged, stamp included
                                      # (every second, and after a restart of the warning node); false: a decision
builtin_interfaces/Time level_since   # since when this level is in force
builtin_interfaces/Time held_until    # until when the hold keeps the level after the wind dropped; zero: no hold
float64 train_speed_mps               # the train's reported speed [m/s]; NaN: unknown
int8 direction                        # TrainApproach.DIRECTION_UP / DOWN; 0: unknown
builtin_interfaces/Time arrival       # expected arrival of the train's head at the site; zero: unknown

railwind_msgs/Auth auth                # source, sequence and MAC (Auth.msg); empty: unsigned
