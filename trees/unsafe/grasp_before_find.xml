<?xml version="1.0" encoding="UTF-8"?>
<!-- UNSAFE on purpose: the grasp comes before the search, so it starts while the bottle
     is not yet found (Grasp's precondition and the precedence property are violated). -->
<root BTCPP_format="4" main_tree_to_execute="GraspBeforeFind">
  <BehaviorTree ID="GraspBeforeFind">
    <Sequence name="fetch">
      <GoTo name="go_kitchen" target="kitchen"/>
      <Grasp name="grasp_right" target="bottle" resources="right_arm"/>
      <FindObject name="find_bottle" target="bottle"/>
      <SetCondition name="mark_found" target="bottle" flag="found"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="SetCondition"><input_port name="target"/><input_port name="flag"/></Action>
    <Action ID="FindObject"><input_port name="target"/></Action>
    <Action ID="GoTo"><input_port name="target"/></Action>
    <Action ID="Grasp"><input_port name="target"/><input_port name="resources"/></Action>
  </TreeNodesModel>
</root>
