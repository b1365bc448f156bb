<?xml version="1.0" encoding="UTF-8"?>
<!-- The palette of restore_config.xml's nodes, as Groot2 edits it (carve takes it with the option nodes).
     A leaf modelled here has exactly these ports (a port the tree sets and the model does
     not declare is an error); RestoreConfig's model is for Groot2, carve takes the plugin's. -->
<root BTCPP_format="4">
  <TreeNodesModel>
    <Action ID="Drive" description="Drive the base to a named place">
      <input_port name="target">a place: door, kitchen</input_port>
      <input_port name="serverPort" default="/navigation_module">skill server name</input_port>
    </Action>
    <Decorator ID="RestoreConfig" description="Restore an entry when the child is done">
      <inout_port name="entry">the blackboard entry to restore</inout_port>
      <input_port name="node_name" default=""/>
    </Decorator>
  </TreeNodesModel>
</root>
