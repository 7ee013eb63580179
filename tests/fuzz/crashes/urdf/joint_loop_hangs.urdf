<?xml version="1.0"?>
<!-- fuzz_urdf (issue 15): a joint whose parent and child are the same link below the
     root. urdfdom accepts it; the walk from tcp up to base_link in urdf_chain_from_model
     never ends (robot-driver hangs at start instead of refusing the file). -->
<robot name="loop">
  <link name="base_link"/>
  <link name="a"/>
  <link name="tcp"/>
  <joint name="j0" type="revolute">
    <parent link="base_link"/>
    <child link="b"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="b"/>
  <joint name="self" type="revolute">
    <parent link="a"/>
    <child link="a"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="to_tcp" type="fixed">
    <parent link="a"/>
    <child link="tcp"/>
  </joint>
</robot>
