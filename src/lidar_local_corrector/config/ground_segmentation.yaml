# Parameters common to every parameter set. The values that differ between the sets live in
# sets/<set>/ground_segmentation.yaml, loaded after this file (corrector.launch param_set:=...):
#   paper      the paper's values (section III.B.1): mode paper, GPF + RANSAC
#   robot      a real robot's values, each with its reason from the vehicle and the sensor (the default)
#   sim_tuned  the values tuned in closed loop on nanuk_sim's terrains (sim_stack.launch; never on a robot)
# Private parameters of the GroundSegmentation nodelet / node (GroundSegmenterParams + wrapper).
# The reconfigurable ones (cfg/GroundSegmentation.cfg) can be changed at run time with
# `rosrun rqt_reconfigure rqt_reconfigure` or `rosrun dynamic_reconfigure dynparam set`.

# --- Wrapper (start-up only) ---
target_frame: base_link      # frame the cloud is transformed into and the outputs are in (frame id, REP-105)
tf_timeout_s: 0.05           # longest wait for the sensor -> target_frame transform per cloud (s, wall clock: ROS time stands still under a lock-stepped simulator)
warn_period_s: 5.0           # throttle period of the bad-input warnings (s)
queue_size: 1                # input queue (clouds); 1 keeps only the newest cloud (count)
num_threads: 1               # threads segmenting one cloud, the callback's own included (count); 1 = no
                             # helper thread. The labels are the same for any count. 2 pays off on clouds
                             # back to back (a bag replayed fast: 6.2 -> 4.9 ms), hardly at 10 Hz on an
                             # otherwise idle 2-core VM; a helper slow to start leaves its work to the callback
cpu_dma_latency_us: -1       # while running, keep idle CPUs out of idle states slower than this to wake (us),
                             # through /dev/cpu_dma_latency (PM QoS, system-wide, needs root); 0 = idle CPUs
                             # poll. -1 = leave the idle states alone. See the README's latency section
points_min_rate_hz: 5.0      # diagnostics: `points` arriving slower than this is a warning (Hz); the VLP-16
points_max_rate_hz: 20.0     # ... and faster than this (Hz); spins at 5-20 Hz, the simulator's at 10 Hz
stale_timeout_s: 0.3         # diagnostics: no cloud for longer than this is an error (s)
max_cloud_delay_s: 0.5       # diagnostics: a cloud whose stamp is older than this on arrival is late (s)

# --- Mode: set by the parameter set (sets/<set>/ground_segmentation.yaml) ---

# --- The paper's GPF + RANSAC (section III.B.1; robust applies them per region) ---
num_lpr: 250                 # N_LPR: lowest points averaged into the low point reference (count)
seed_threshold: 0.8          # tau_seed: seeds lie at most this above the LPR (m)
distance_threshold: 0.1      # tau_dist: ground lies within this of the plane n.x + d = 0, eq. 3 (m)
num_iterations: 3            # plane refinement iterations (count)
ransac_max_iterations: 100   # RANSAC hypotheses per plane fit (count)
ransac_threshold: 0.1        # RANSAC inlier distance on the seeds (m)
min_points: 250              # fewer finite points than this: no segmentation, the corrector is BLIND (count)

# --- Robust mode: outlier rejection (heights in target_frame) ---
ground_z_nominal: 0.0        # expected ground height at the sensor's foot in base_link (m)
auto_ground_z: true          # estimate the ground height near the sensor from the z histogram (bool)
auto_ground_min_fraction: 0.05  # a 0.1 m layer is ground-dense with this share of the near points (fraction)
below_ground_margin: 1.0     # points lower than the ground height - this are never seeds (m)
min_range: 1.0               # points nearer than this to the sensor (horizontal) are the robot itself (m)
                             # (the UGV body is about 1 m long; KITTI's car needs 2.7)
max_range: 80.0              # points beyond this (horizontal) are left non-ground (m)
max_point_height: 4.0        # points higher than the ground height + this are never ground (m)

# --- Robust mode: concentric zone model (start-up only; radii in m from the sensor) ---
zone_edges: [1.0, 12.0, 24.0, 44.0, 80.0]  # zone boundaries, first = min_range (m)
zone_rings: [3, 4, 4, 4]                   # radial subdivisions per zone (count)
zone_sectors: [16, 32, 54, 32]             # angular subdivisions per zone (count)
region_num_lpr: 20                 # lowest points of a region averaged into its LPR (count)
# region_seed_threshold, region_distance_threshold, region_below_threshold: per parameter set
region_min_points: 10              # regions with fewer points use their reference plane (count)
max_region_tilt: 0.6               # region planes tilted more than this from vertical z are not ground (rad)
# max_height_jump, max_height_drop: per parameter set
max_grade_change: 0.05             # both limits grow by this per metre of distance between regions (m/m)
# max_normal_change: per parameter set
local_plane_radius: 12.0           # the published ground_plane is fitted within this horizontal range (m)
