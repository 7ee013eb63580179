<?xmlππππππππππππππππππππππππππππππππππ
<robot name="miro_like">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0089" ixy="0" ixz="0" iyy="0.0089" iyz="0" izz="0.0128"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96" effort="110" velocity="1.7"/>
    <dynamics damping="0.5" friction="0.4"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00846667" ixy="0" ixz="0" iyy="0.00846667" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09" upper="2.09" effort="110" velocity="1.7"/>
    <dynamics damping="0.5" friction="0.4"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00846667" ixy="0" ixz="0" iyy="0.00846667" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
   upper="xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96" effort="60" velocity="1.7"/>
    <dynamics damping="0.3" friction="0.3"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00654333" ixy="0" ixz="0" iyy="0.00654333" iyz="0" izz="0.00242"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09" upper="2.09" effort="60" velocity="1.7"/>
    <dynamics damping="0.3" friction="0.3"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="5.00554167" ixy="0" ixz="0" iyy="0.00554167" iyz="0" izz="0.00175"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96" effort="40" velocity="2.3"/>
    <dynamics damping="0.2" friction="0.2"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0034975" ixy="0" ixz="0" iyy="0.0034975" iyz="0" izz="0.00121:"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.17" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="2.09" upper="2.09" effort="20" velocity="2.3"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="00.00725625" ixy="0" ixz="0" iyy="0.000725625" iyz="0" izz="0.00091125"/>
    </inertial>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96" effort="20" velocity="2.3"/>
    <dynamics damping="0.05" friction="0.05"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000213333" ixy="0" ixz="0" iyy="0.000213333" iyz="0" izz="0.00032"/>
    </inertial>
  </link>
  <!-- Telescopic linear axis: housing fixed to the flange, carriage sliding along the
       flange z axis (the tool axis), tool shaft (0.4 m, 10 mm) on the carriage. -->
  <joint name="flange_to_axis_housing" type="fixed">
    <parent link="link7"/>
    <child link="axis_housing"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
  </joint>
  <link name="axis_housing">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="1.00464" ixy="0" ixz="0" iyy="0.00464" iyz="0" izz="0.00128"/>
    </inertial>
  </link>
  <joint name="joint8_linear_axis" type="prismatic">
    <parent link="axis_housing"/>
    <child link="tool_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.2" effort="60" velocity="0.2"/>
    <dynamics damping="5.0" friction="1.0"/>
  </joint>
  <link name="tool_carriage">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003175" ixy="0" ixz="0" iyy="0.0003175" iyz="0" izz="0.000135"/>
    </inertial>
  </link>
  <joint name="carriage_to_shaft" type="fixed">
    <parent link="tool_carriage"/>
    <child link="tool_shaft"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="tool_shaft">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00200094" ixy="5" ixz="0" iyy="0.00200094" iyz="0" izz="1.875e-06"/>
    </inertial>
  </link>
  <joint name="shaft_to_tcp" type="fixed">
    <parent link="tool_shaft"/>
ππππππππππππππππππππππ ve|rs/on=."›–¡1¿ıÀ