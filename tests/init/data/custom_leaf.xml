<root BTCPP_format="4" main_tree_to_execute="Dock">
  <!-- A Nav2 drive, then a custom docking skill the Nav2 library does not know. -->
  <BehaviorTree ID="Dock">
    <Fallback name="dock_or_wait">
      <Sequence name="dock">
        <FollowPath path="{path}" controller_id="FollowPath"/>
        <ApproachCharger speed="0.05" charger="{charger}"/>
      </Sequence>
      <Wait wait_duration="1"/>
    </Fallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="ApproachCharger">
      <input_port name="speed" type="double" default="0.1">Approach speed [m/s]</input_port>
      <output_port name="charger" type="std::string">The charger docked at</output_port>
    </Action>
  </TreeNodesModel>
</root>
