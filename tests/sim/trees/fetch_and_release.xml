<?xml version="1.0" encoding="UTF-8"?>
<!-- Fetch the bottle, carry it home, let go of it (tests/sim/test_mujoco_run.py). -->
<root BTCPP_format="4" main_tree_to_execute="FetchAndRelease">
  <BehaviorTree ID="FetchAndRelease">
    <Sequence name="all">
      <FindObject name="find_bottle" target="bottle" serverPort="/perception_module"/>
      <SetCondition name="mark_found" target="bottle" flag="found" serverPort="/blackboard"/>
      <GoTo name="go_kitchen" target="kitchen" serverPort="/navigation_module"/>
      <Grasp name="grasp_left" target="bottle" resources="left_arm" serverPort="/grasping_module"/>
      <GoTo name="go_home" target="home" serverPort="/navigation_module"/>
      <Release name="release" resources="left_arm" serverPort="/grasping_module"/>
    </Sequence>
  </BehaviorTree>
</root>
