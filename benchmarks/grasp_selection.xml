<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="GraspOnce">
  <!-- The grasp selection benchmark's tree: register the fixed cameras' cloud, detect, select, execute (lift) -->
  <BehaviorTree ID="GraspOnce">
    <Sequence>
      <RegisterCloud cameras="left;right" cloud="{cloud}"/>
      <DetectGrasps cloud="{cloud}" support="floor" grasps="{grasps}"/>
      <SelectGrasp grasps="{grasps}" support="floor" cloud="{cloud}" grasp="{grasp}"/>
      <ExecuteGrasp grasp="{grasp}" cloud="{cloud}" stages="{stages}"/>
    </Sequence>
  </BehaviorTree>
</root>
