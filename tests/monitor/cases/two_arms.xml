<?xml version="1.0" encoding="UTF-8"?>
<!-- UNSAFE on purpose: the two grasps run side by side with the same arm. -->
<root BTCPP_format="4" main_tree_to_execute="TwoArms">
  <BehaviorTree ID="TwoArms">
    <Sequence name="fetch">
      <Script name="mark_found" code="found := true"/>
      <Move name="go_kitchen"/>
      <Parallel name="grasp_twice" success_count="2" failure_count="1">
        <GraspRight name="grasp_a"/>
        <GraspRight name="grasp_b"/>
      </Parallel>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Move"/>
    <Action ID="GraspRight"/>
    <Action ID="GraspLeft"/>
  </TreeNodesModel>
</root>
