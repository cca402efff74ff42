<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's "collect all" task: everything from the pick point into the basket, then all of it into the bin. -->
<root BTCPP_format="4" main_tree_to_execute="CollectAll">
  <include path="goto.xml"/>
  <include path="pick_place.xml"/>

  <!-- Collect all: to the pick point, floor -> basket until no grasp is found; to the drop point, basket -> bin until no grasp is found -->
  <BehaviorTree ID="CollectAll">
    <Sequence>
      <SubTree ID="GoTo" name="to_pick" goal="{pick_goal}" plans="{pick_plans}" plan_reasons="{pick_plan_reasons}"/>
      <!-- As the paper's planner: grasp requests until none is found, then off to the drop point with what the
           basket holds, even when the last attempts at the pile failed (the run's ground truth judges the task). -->
      <ForceSuccess>
        <SubTree ID="ClearArea" name="floor_to_basket" source="floor" destination="basket" attempt="{pick_attempt}" readjust_target="objects"
                 max_picks="{max_picks}" max_failures="{max_failures}" max_rounds="{max_rounds}"/>
      </ForceSuccess>
      <!-- Not off to the drop point with a blocked arm (MoveArm's recovery did not free it): the task fails here. -->
      <ArmFree/>
      <SubTree ID="GoToBin" name="to_drop" goal="{drop_goal}" plans="{drop_plans}" plan_reasons="{drop_plan_reasons}"/>
      <SubTree ID="ClearArea" name="basket_to_bin" source="basket" destination="bin" attempt="{drop_attempt}" readjust_target="bin"
               max_picks="{max_picks}" max_failures="{max_failures}" max_rounds="{max_rounds}"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="CollectAll">
      <input_port name="pick_goal">where the robot works at the pick point, map frame: x;y;yaw (the trial sets it)</input_port>
      <input_port name="drop_goal">where the robot works at the drop point, map frame: x;y;yaw (the trial sets it)</input_port>
      <input_port name="max_picks" default="30">objects to move at most per area (attempts: at most max_picks x max_failures)</input_port>
      <input_port name="max_failures" default="3">attempts in a row that may fail before a round at an area ends with a look</input_port>
      <input_port name="max_rounds" default="3">rounds (picks, then a look) per area at most while objects are still seen there</input_port>
      <output_port name="pick_plans">how many plans the pick goal needed</output_port>
      <output_port name="drop_plans">how many plans the drop goal needed</output_port>
      <output_port name="pick_attempt">the last floor attempt's class</output_port>
      <output_port name="drop_attempt">the last basket attempt's class</output_port>
    </SubTree>
  </TreeNodesModel>
</root>
