<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="PlanGrasp">
  <!-- Look at the pick area with the fixed cameras, find grasps, choose the best one the arm reaches -->
  <BehaviorTree ID="PlanGrasp">
    <Sequence>
      <RegisterCloud cameras="left;right" cloud="{cloud}"/>
      <DetectGrasps cloud="{cloud}" grasps="{grasps}"/>
      <SelectGrasp grasps="{grasps}" support="floor" cloud="{cloud}" grasp="{grasp}"/>
    </Sequence>
  </BehaviorTree>
</root>
