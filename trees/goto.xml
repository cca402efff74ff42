<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="GoToGoal">
  <!-- Drive to the pose {goal} on the prior map, then readjust the base by the paper's rule on the fixed cameras -->
  <BehaviorTree ID="GoToGoal">
    <SubTree ID="GoTo" goal="{goal}" plans="{plans}" plan_reasons="{plan_reasons}"/>
  </BehaviorTree>

  <!-- To the pick point: navigate (the goal faces the objects), then readjust toward them -->
  <BehaviorTree ID="GoTo">
    <Sequence>
      <Navigate goal="{goal}" target="objects" plans="{plans}" plan_reasons="{plan_reasons}"/>
      <ReadjustBase target="objects"/>
    </Sequence>
  </BehaviorTree>

  <!-- To the drop point: navigate (the goal faces the bin), then readjust toward it -->
  <BehaviorTree ID="GoToBin">
    <Sequence>
      <Navigate goal="{goal}" target="bin" plans="{plans}" plan_reasons="{plan_reasons}"/>
      <ReadjustBase target="bin"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="GoTo">
      <input_port name="goal">where to go, map frame: x;y;yaw</input_port>
      <output_port name="plans">how many plans the goal needed</output_port>
      <output_port name="plan_reasons">why each plan was made</output_port>
    </SubTree>
    <SubTree ID="GoToBin">
      <input_port name="goal">where to go, map frame: x;y;yaw</input_port>
      <output_port name="plans">how many plans the goal needed</output_port>
      <output_port name="plan_reasons">why each plan was made</output_port>
    </SubTree>
  </TreeNodesModel>
</root>
