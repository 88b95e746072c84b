# Parameter set robot, GroundSegmentation: for a real UGV with a real spinning LiDAR. Each value from the
# vehicle (Husky-class, urdf/nanuk.urdf of nanuk_description: wheel radius 0.165 m, ground clearance 0.13 m) or the
# sensor (a VLP-16: range accuracy +-3 cm), not from the simulator's hazards. The thresholds the vehicle
# does not constrain are the struct's defaults, measured on real labelled SemanticKITTI scans
# (scripts/bench_segmentation).
mode: robust                       # region-wise planes: one plane cannot follow real ground (enum)
region_seed_threshold: 0.2         # (m) struct default, from the real-scan benchmark
region_distance_threshold: 0.105   # (m) struct default, from the real-scan benchmark: 3.5 sigma of the sensor's
                                   # 3 cm range noise
region_below_threshold: 0.10       # (m) ground lies at most this below the region plane: above the sensor's
                                   # 3 sigma (0.09 m), under the wheel's step limit (0.6 x 0.165 m radius)
max_height_jump: 0.25              # (m) struct default, from the real-scan benchmark
max_height_drop: 0.13              # (m) the vehicle's ground clearance: a region plane dropping more than the
                                   # chassis can straddle is rejected and stays non-ground
max_normal_change: 0.2             # (rad) struct default, from the real-scan benchmark
