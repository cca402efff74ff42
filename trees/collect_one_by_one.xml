<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's "collect one by one" task: one object per round trip between the pick and the drop point. -->
<root BTCPP_format="4" main_tree_to_execute="CollectOneByOne">
  <include path="goto.xml"/>
  <include path="pick_place.xml"/>

  <!-- Collect one by one: [to the pick point, floor -> basket, to the drop point, basket -> bin] until nothing is detected at the pick point -->
  <BehaviorTree ID="CollectOneByOne">
    <!-- At most max_trips round trips; the loop ends with SUCCESS only when the pick point looks empty. -->
    <RetryUntilSuccessful num_attempts="{max_trips}">
      <Sequence>
        <!-- A blocked arm (MoveArm's recovery did not free it) ends every trip at once: no drive, no pick. -->
        <ArmFree/>
        <SubTree ID="GoTo" name="to_pick" goal="{pick_goal}" plans="{pick_plans}" plan_reasons="{pick_plan_reasons}"/>
        <Fallback>
          <SubTree ID="AreaEmpty" name="nothing_left" source="floor" detect_error="{floor_detect_error}"/>
          <Sequence>
            <RetryUntilSuccessful num_attempts="{max_failures}">
              <SubTree ID="PickOne" name="floor_to_basket" source="floor" destination="basket"
                       attempt="{pick_attempt}" detect_error="{floor_detect_error}"/>
            </RetryUntilSuccessful>
            <SubTree ID="GoToBin" name="to_drop" goal="{drop_goal}" plans="{drop_plans}" plan_reasons="{drop_plan_reasons}"/>
            <SubTree ID="ClearArea" name="basket_to_bin" source="basket" destination="bin" attempt="{drop_attempt}" readjust_target="bin"
                     max_picks="{max_trips}" max_failures="{max_failures}" max_rounds="{max_rounds}"/>
            <!-- One trip done: fail the round so that the loop goes back to the pick point. -->
            <AlwaysFailure name="next_trip"/>
          </Sequence>
        </Fallback>
      </Sequence>
    </RetryUntilSuccessful>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="CollectOneByOne">
      <input_port name="pick_goal">where the robot works at the pick point, map frame: x;y;yaw (the trial sets it)</input_port>
      <input_port name="drop_goal">where the robot works at the drop point, map frame: x;y;yaw (the trial sets it)</input_port>
      <input_port name="max_trips" default="20">rounds at the pick point at most (each moves one object when it goes well; a failed drive or pick also takes one)</input_port>
      <input_port name="max_failures" default="3">attempts in a row that may fail before a pick is given up</input_port>
      <input_port name="max_rounds" default="3">rounds (picks, then a look) at the basket at most while objects are still seen in it</input_port>
      <output_port name="pick_plans">how many plans the last pick goal needed</output_port>
      <output_port name="drop_plans">how many plans the last drop goal needed</output_port>
      <output_port name="pick_attempt">the last floor attempt's class</output_port>
      <output_port name="drop_attempt">the last basket attempt's class</output_port>
    </SubTree>
  </TreeNodesModel>
</root>
