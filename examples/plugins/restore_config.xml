<?xml version="1.0" encoding="UTF-8"?>
<!-- Drive through the door slowly, then on to the kitchen at normal speed. RestoreConfig
     (the plugin restore_config.py beside this file) ends the slow mode that go_slow
     starts, when the drive to the door is over, however it ends. The leaves' models are
     in the palette restore_config.nodes.xml (given with the option nodes). -->
<root BTCPP_format="4" main_tree_to_execute="ThroughTheDoor">
  <BehaviorTree ID="ThroughTheDoor">
    <Sequence name="mission">
      <Script name="normal_speed" code="slow := false"/>
      <RestoreConfig name="restore_speed" entry="{slow}">
        <Sequence name="through_door">
          <Script name="go_slow" code="slow := true"/>
          <Drive name="drive_door" target="door"/>
        </Sequence>
      </RestoreConfig>
      <Drive name="drive_kitchen" target="kitchen"/>
    </Sequence>
  </BehaviorTree>
</root>
