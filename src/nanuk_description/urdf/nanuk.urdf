<?xml version="1.0"?>
<!--
  Nanuk-like four-wheel skid-steer UGV (Compusult's Nanuk has no public specification).
  Figures are Husky-class (Clearpath Husky A200 public data), rounded:
    overall footprint      1.00 m long x 0.67 m wide (wheel track 0.555 m + tyre width 0.114 m)
    total mass             50 kg  (chassis 41.2 kg, four wheels 2.0 kg each, LiDAR 0.8 kg)
    wheel radius           0.165 m, tyre width 0.114 m
    wheelbase              0.512 m (axles at x = +-0.256 m), track 0.555 m (wheels at y = +-0.2775 m)
    chassis box            0.98 x 0.44 x 0.25 m, bottom 0.13 m above flat ground (ground clearance)
    max speed              1.0 m/s linear, 2.0 rad/s angular (simulator limits, config/sim.yaml)
    wheel joint limits     velocity 6.06 rad/s (= 1.0 m/s / 0.165 m), effort 40 N m per wheel
    friction               tyre friction 0.9 (Bullet multiplies it by the ground's 1.0), lateral (along the
                           axle) scaled by 0.5 with Bullet's anisotropic friction, rolling 0.0
  Wheel COLLISION shapes are spheres of the tyre radius cut to the tyre width (meshes/tyre_collision.obj,
  made by python3 -m nanuk_description.tyre_mesh; visuals are cylinders): Bullet's cylinder-on-heightfield
  contact jitters and made the skid-steer drift ~1 m sideways in 10 m of straight driving, a sphere's crown
  has one clean contact point per wheel, and cut to the tyre's width it does not stick out beyond the tyre
  sides (a whole sphere did, by 0.11 m: the vehicle was 0.885 m wide at axle height, not 0.669 m).
  Bullet reports the base pose at the centre of mass (inertial origin, z = +0.09 m); the simulator
  converts it back to the base_link origin.
  Frames: base_link origin at the middle of the four wheel centres (axle height: 0.165 m above flat
  ground), x forward, y left, z up (REP-103). The lidar link is the default mount pose; the simulator's
  ~lidar/mount_* parameters set the pose actually used for the rays and the base_link -> lidar TF.
-->
<robot name="nanuk">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="41.2"/>
      <inertia ixx="0.879" ixy="0" ixz="0" iyy="3.512" iyz="0" izz="3.962"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.98 0.44 0.25"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.98 0.44 0.25"/></geometry>
    </collision>
  </link>

  <!-- Wheels: cylinders turned so their axis is y; continuous joints about y. -->
  <link name="front_left_wheel">
    <inertial><mass value="2.0"/><inertia ixx="0.0158" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0158"/></inertial>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.165" length="0.114"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="package://nanuk_description/meshes/tyre_collision.obj"/></geometry></collision>
    <contact><lateral_friction value="0.9"/><rolling_friction value="0.0"/></contact>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_left_wheel"/>
    <origin xyz="0.256 0.2775 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="40" velocity="6.06"/>
  </joint>

  <link name="front_right_wheel">
    <inertial><mass value="2.0"/><inertia ixx="0.0158" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0158"/></inertial>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.165" length="0.114"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="package://nanuk_description/meshes/tyre_collision.obj"/></geometry></collision>
    <contact><lateral_friction value="0.9"/><rolling_friction value="0.0"/></contact>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_right_wheel"/>
    <origin xyz="0.256 -0.2775 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="40" velocity="6.06"/>
  </joint>

  <link name="rear_left_wheel">
    <inertial><mass value="2.0"/><inertia ixx="0.0158" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0158"/></inertial>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.165" length="0.114"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="package://nanuk_description/meshes/tyre_collision.obj"/></geometry></collision>
    <contact><lateral_friction value="0.9"/><rolling_friction value="0.0"/></contact>
  </link>
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_left_wheel"/>
    <origin xyz="-0.256 0.2775 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="40" velocity="6.06"/>
  </joint>

  <link name="rear_right_wheel">
    <inertial><mass value="2.0"/><inertia ixx="0.0158" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0158"/></inertial>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.165" length="0.114"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="package://nanuk_description/meshes/tyre_collision.obj"/></geometry></collision>
    <contact><lateral_friction value="0.9"/><rolling_friction value="0.0"/></contact>
  </link>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_right_wheel"/>
    <origin xyz="-0.256 -0.2775 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="40" velocity="6.06"/>
  </joint>

  <!-- VLP-16-like LiDAR (0.83 kg, 103 mm diameter, 72 mm tall), visual only: rays never hit it. -->
  <link name="lidar">
    <inertial><mass value="0.8"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <visual><geometry><cylinder radius="0.0515" length="0.072"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
  </link>
  <joint name="lidar_joint" type="fixed">
    <parent link="base_link"/><child link="lidar"/>
    <origin xyz="0.2 0 0.5" rpy="0 0 0"/>
  </joint>
</robot>
