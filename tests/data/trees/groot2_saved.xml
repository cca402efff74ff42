<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4">
  <BehaviorTree ID="MainTree">
    <Sequence name="main_sequence">
      <SubTree ID="Sub" name="first" _autoremap="false"/>
      <SubTree ID="Sub" name="second" _autoremap="false"/>
      <Sleep msec="300"/>
      <AlwaysSuccess/>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="Sub">
    <Sequence>
      <Sleep msec="200"/>
      <AlwaysSuccess/>
    </Sequence>
  </BehaviorTree>

  <!-- Description of Node Models (used by Groot) -->
  <TreeNodesModel>
    <Action ID="Sleep" editable="true">
      <input_port name="msec"/>
    </Action>
  </TreeNodesModel>
</root>
