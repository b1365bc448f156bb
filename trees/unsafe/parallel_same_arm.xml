<?xml version="1.0" encoding="UTF-8"?>
<!-- UNSAFE on purpose: two grasps with the right arm run side by side under a Parallel,
     so the right arm is held by two running skills (resource exclusion is violated). -->
<root BTCPP_format="4" main_tree_to_execute="ParallelSameArm">
  <BehaviorTree ID="ParallelSameArm">
    <Sequence name="fetch">
      <FindObject name="find_bottle" target="bottle"/>
      <SetCondition name="mark_found" target="bottle" flag="found"/>
      <GoTo name="go_kitchen" target="kitchen"/>
      <Parallel name="grasp_twice" success_count="1" failure_count="2">
        <Grasp name="grasp_a" target="bottle" resources="right_arm"/>
        <Grasp name="grasp_b" target="bottle" resources="right_arm"/>
      </Parallel>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="SetCondition"><input_port name="target"/><input_port name="flag"/></Action>
    <Action ID="FindObject"><input_port name="target"/></Action>
    <Action ID="GoTo"><input_port name="target"/></Action>
    <Action ID="Grasp"><input_port name="target"/><input_port name="resources"/></Action>
  </TreeNodesModel>
</root>
