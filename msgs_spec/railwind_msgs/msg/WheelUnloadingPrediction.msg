# The predicted windward wheel unloading ratio D = (P0 - P_L)/P0 (Eq. 14) of one train at one site.

std_msgs/Header header                # stamp: time of the gust estimate the prediction used

string train_id
string site_id
string vehicle_type

float64 train_speed_mps               # train speed the prediction is for [m/s]
float64 wind_speed_mps                # wind used (3-s gust after corrections) [m/s]
float64 beta_w_rad                    # angle of attack of that wind relative to the track [rad]

float64 d_static                      # quasi-static ratio, Eqs. (10)-(14)
float64 daf                           # dynamic amplification factor, Eq. (35); 1.0 on open line
float64 steady_factor                 # the vehicle's steady multibody / quasi-static ratio at this speed where
                                      # above 1, else 1 (railwind_ros/physics/mbs/steady.py)
float64 d_dynamic                     # d_static * daf * steady_factor: the ratio the warning is based on
float64 d_multibody                   # maximum ratio of a reduced multibody run; NaN when not run

float64 limit_ratio                   # the ratio limit D_lim the safe speed is computed for
float64 safe_speed_mps                # highest train speed keeping d_dynamic (its daf and steady factor at
                                      # that speed) below limit_ratio [m/s]; 0: none;
                                      # NaN: not computed (d_dynamic < half the limit at the train's speed)

uint8 METHOD_QUASI_STATIC = 0         # open line: d_dynamic = d_static * steady_factor
uint8 METHOD_QUASI_STATIC_DAF = 1     # tunnel exit: Eq. (35) applied
uint8 METHOD_MULTIBODY = 2            # a multibody run supplied d_multibody
uint8 method

uint8 gust_quality                    # GustEstimate.quality of the wind used

# The gust forecast the prediction rests on (railwind_ros/forecast.py). wind_speed_mps above is the
# wind the ratio was computed for: the forecast maximum 3-s gust over the train's exposure when a
# forecast was made, else the current 3-s gust.
float64 gust_now_mps                  # the site's current 3-s gust [m/s]
float64 forecast_gust_mps             # forecast largest 3-s gust until the tail leaves the site [m/s]; NaN: no forecast
float64 forecast_horizon_s            # horizon of that forecast, from the estimate's stamp [s]
float64 exceedance_probability        # probability that the observed maximum exceeds forecast_gust_mps

railwind_msgs/Auth auth                # source, sequence and MAC (Auth.msg); empty: unsigned
