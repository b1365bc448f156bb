<?xml version="1.0" encoding="UTF-8"?>
<!-- The seed's mission: find the bottle, go to the kitchen, grasp it with the right arm
     or else the left arm; ask for help when that fails. Leaves name their skill server
     with serverPort; resources names the arm a grasp holds while it runs. -->
<root BTCPP_format="4" main_tree_to_execute="FetchBottle">
  <BehaviorTree ID="FetchBottle">
    <Fallback name="fetch_or_ask">
      <Sequence name="fetch">
        <Fallback name="find">
          <CheckCondition name="bottle_found" target="bottle" flag="found" serverPort="/blackboard"/>
          <Sequence name="search">
            <FindObject name="find_bottle" target="bottle" serverPort="/perception_module"/>
            <SetCondition name="mark_found" target="bottle" flag="found" serverPort="/blackboard"/>
          </Sequence>
        </Fallback>
        <GoTo name="go_kitchen" target="kitchen" serverPort="/navigation_module"/>
        <Fallback name="grasp_either_arm">
          <Grasp name="grasp_right" target="bottle" resources="right_arm" serverPort="/grasping_module"/>
          <Grasp name="grasp_left" target="bottle" resources="left_arm" serverPort="/grasping_module"/>
        </Fallback>
      </Sequence>
      <AskForHelp name="ask_help" serverPort="/speech_module"/>
    </Fallback>
  </BehaviorTree>

  <TreeNodesModel>
    <Condition ID="CheckCondition" description="Is the flag of the target set on the blackboard?">
      <input_port name="target">blackboard target, e.g. bottle</input_port>
      <input_port name="flag">the property checked</input_port>
      <input_port name="serverPort" default="/blackboard">skill server name</input_port>
    </Condition>
    <Action ID="SetCondition" description="Set the flag of the target to true">
      <input_port name="target"/>
      <input_port name="flag"/>
      <input_port name="serverPort" default="/blackboard"/>
    </Action>
    <Action ID="ResetCondition" description="Set the flag of the target to false">
      <input_port name="target"/>
      <input_port name="flag"/>
      <input_port name="serverPort" default="/blackboard"/>
    </Action>
    <Action ID="FindObject" description="Look for the target with the head camera">
      <input_port name="target"/>
      <input_port name="serverPort" default="/perception_module"/>
    </Action>
    <Action ID="GoTo" description="Drive the base to a named place">
      <input_port name="target">a place: kitchen, table, home</input_port>
      <input_port name="serverPort" default="/navigation_module"/>
    </Action>
    <Action ID="Grasp" description="Grasp the target with one arm">
      <input_port name="target"/>
      <input_port name="resources">right_arm or left_arm</input_port>
      <input_port name="serverPort" default="/grasping_module"/>
    </Action>
    <Action ID="Release" description="Open the gripper of an arm">
      <input_port name="resources"/>
      <input_port name="serverPort" default="/grasping_module"/>
    </Action>
    <Action ID="AskForHelp" description="Ask a person for help">
      <input_port name="serverPort" default="/speech_module"/>
    </Action>
  </TreeNodesModel>
</root>
