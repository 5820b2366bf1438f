# Message authentication after the EN 50159 model for open transmission systems: every railwind
# safety message carries who signed it, a sequence number and a MAC, so a receiver can reject a
# forged, replayed, re-sequenced or corrupted message (railwind_ros/security.py; README "Security").
# An all-empty Auth (sequence 0, empty mac) is an unsigned message.

string source_id                      # the signer: a node, sensor driver or `bag play` instance, unique in the graph
uint64 sequence                       # strictly increasing per source_id and topic, from 1; 0: unsigned. railwind's
                                      # signers use max(last + 1, wall clock in ns): it dates the signature, so a
                                      # receiver can refuse a sample written to DDS long after it was signed
builtin_interfaces/Time signed_at     # the signer's clock when it signed (ROS time: wall, or /clock under use_sim_time),
                                      # for the receiver's age check; header.stamp is data time and may be old in a replay
string key_id                         # id of the key (in the key file) that made the MAC, for key rotation
uint8[] mac                           # HMAC-SHA256 (32 bytes) over the canonical encoding of every other field
