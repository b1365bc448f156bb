<?xml version="1.0" encoding="UTF-8"?>
<!-- UNSAFE on purpose: the grasp is retried forever, and a grasp may always fail, so
     a run can loop without ever holding the bottle (a lasso-shaped counterexample). -->
<root BTCPP_format="4" main_tree_to_execute="UnboundedRetry">
  <BehaviorTree ID="UnboundedRetry">
    <RetryUntilSuccessful name="retry_forever" num_attempts="-1">
      <Grasp name="grasp_right" target="bottle" resources="right_arm"/>
    </RetryUntilSuccessful>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="Grasp"><input_port name="target"/><input_port name="resources"/></Action>
  </TreeNodesModel>
</root>
