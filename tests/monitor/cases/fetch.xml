<?xml version="1.0" encoding="UTF-8"?>
<!-- Safe: one arm at a time; the flag is set (a Script) in a tick before the grasp starts. -->
<root BTCPP_format="4" main_tree_to_execute="Fetch">
  <BehaviorTree ID="Fetch">
    <Sequence name="fetch">
      <Check name="battery_ok"/>
      <Script name="mark_found" code="found := true"/>
      <Move name="go_kitchen"/>
      <Fallback name="grasp_any">
        <GraspRight name="grasp_right"/>
        <GraspLeft name="grasp_left"/>
      </Fallback>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="Check"/>
    <Action ID="Move"/>
    <Action ID="GraspRight"/>
    <Action ID="GraspLeft"/>
  </TreeNodesModel>
</root>
