# (Named ...Stamped: the core library has a struct lidar_local_corrector::GroundPlane.)
# Ground plane found by the GroundSegmentation nodelet in one cloud, in header.frame_id (base_link).
# The plane is n . p + offset = 0 with |n| = 1 and n.z >= 0 (the normal points up).
# header.stamp is the stamp of the input cloud, so it pairs exactly with the obstacle cloud.
Header header
geometry_msgs/Vector3 normal   # unit normal of the plane (dimensionless)
float64 offset                 # plane offset d of n . p + d = 0 (m)
uint32 inliers                 # points within tau_dist of the plane in the last fit (count)
uint32 input_points            # finite points handed to the segmenter (count)
uint32 ground_points           # points labelled ground (count)
uint32 obstacle_points         # points labelled non-ground (count)
bool valid                     # false: no plane in this cloud (empty, too few points, no x/y/z, ...)
string reason                  # why the plane is invalid; empty when valid
float64 received_wall_time     # wall clock when the cloud reached GroundSegmentation (s since epoch), for latency
float64 processing_time        # wall time GroundSegmentation spent on this cloud: convert, segment, publish (s)
