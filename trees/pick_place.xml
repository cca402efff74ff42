<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="ClearArea">
  <!-- Pick one object from {source} (floor|basket) and drop it into {destination} (basket|bin) -->
  <BehaviorTree ID="PickOne">
    <Sequence>
      <!-- ExecuteGrasp looks from the pre-grasp and fails (OBJECT_MOVED) when the object has left the grasp
           (the wind, a finger brushing it): then the robot registers and chooses again, three times at most. -->
      <!-- Not again where the last look found nothing (ObjectsSeen: DetectGrasps said NO_OBJECTS). -->
      <Fallback>
        <SubTree ID="RegisterAndGrasp" name="grasp" _autoremap="true"/>
        <Sequence>
          <ObjectsSeen detect_error="{detect_error}"/>
          <SubTree ID="RegisterAndGrasp" name="grasp_again" _autoremap="true"/>
        </Sequence>
        <Sequence>
          <ObjectsSeen detect_error="{detect_error}"/>
          <SubTree ID="RegisterAndGrasp" name="grasp_once_more" _autoremap="true"/>
        </Sequence>
      </Fallback>
      <CheckHandState held="{held}"/>
      <!-- The drop point over the bin comes from the fixed cameras' view of it (the paper's rule), not from the
           cloud the grasp was found in (over the basket, the hand-eye camera's). -->
      <RegisterCloud source="fixed" over="floor" cloud="{view}"/>
      <ComputeDropPoint target="{destination}" cloud="{view}" grasp="{grasp}" grasped_in="{cloud}" source="{source}"
                        pose="{drop_pose}"/>
      <DropAt pose="{drop_pose}" cloud="{cloud}" container="{destination}" attempt="{attempt}"/>
    </Sequence>
  </BehaviorTree>

  <!-- Register {source}, find and choose a grasp, execute it up to the lift (PickOne's first half) -->
  <BehaviorTree ID="RegisterAndGrasp">
    <Sequence>
      <!-- A blocked arm (MoveArm's recovery did not free it) fails each try at once: grasping again cannot free it. -->
      <ArmFree/>
      <!-- The arm out of the fixed cameras' view (after a failed attempt it may be over the pile). -->
      <MoveArm goal="home"/>
      <!-- The fixed cameras over the floor; over the basket, which they cannot see into, the hand-eye
           camera from three view poses (source="auto" chooses by over). -->
      <RegisterCloud source="auto" over="{source}" cloud="{cloud}"/>
      <DetectGrasps cloud="{cloud}" support="{source}" grasps="{grasps}" objects="{objects}" error_code="{detect_error}"/>
      <SelectGrasp grasps="{grasps}" support="{source}" cloud="{cloud}" objects="{objects}" grasp="{grasp}"/>
      <ExecuteGrasp grasp="{grasp}" cloud="{cloud}" source="{source}" attempt="{attempt}"/>
    </Sequence>
  </BehaviorTree>

  <!-- PickOne again and again until DetectGrasps finds nothing on {source}; at most {max_picks} picks, {max_failures} failed in a row, {max_rounds} rounds -->
  <BehaviorTree ID="ClearArea">
    <!-- A round picks until the picks are done, max_failures attempts in a row failed, or the area is empty
         (PickOne then fails at DetectGrasps until the retries run out), then readjusts the base toward
         {readjust_target} and looks. Failures in a row (an object that slipped, one pushed to where no grasp
         reaches) do not end the clearing while something is still seen: the readjust brings what is left
         (objects the picks pushed away, what lay beyond the first ones) nearer the arm, the next round tries
         again, and the area is left only when it looks empty or the rounds run out. The readjust is best
         effort: one stopped by its bounds still lets the look and the next round go on. A blocked arm (ArmFree:
         MoveArm's recovery did not free it) fails each pick and each round at once, so the clearing fails within
         the tick instead of repeating the stuck move max_rounds x max_picks x max_failures times. -->
    <Sequence>
      <!-- No look at this area yet (a ClearArea of one trip is the same subtree in the next). -->
      <SetBlackboard output_key="detect_error" value="0"/>
      <RetryUntilSuccessful num_attempts="{max_rounds}">
        <Sequence>
          <ArmFree/>
          <ForceSuccess>
            <Repeat num_cycles="{max_picks}">
              <!-- A pick found the area empty: the round goes on to its readjust and look at once. -->
              <RetryUntilSuccessful num_attempts="{max_failures}">
                <Sequence>
                  <ObjectsSeen detect_error="{detect_error}"/>
                  <SubTree ID="PickOne" name="pick" source="{source}" destination="{destination}" attempt="{attempt}"
                           detect_error="{detect_error}"/>
                </Sequence>
              </RetryUntilSuccessful>
            </Repeat>
          </ForceSuccess>
          <!-- The arm out of the fixed cameras' view before they steer the base. -->
          <MoveArm goal="home"/>
          <ForceSuccess>
            <ReadjustBase target="{readjust_target}"/>
          </ForceSuccess>
          <!-- The verdict: SUCCESS only when nothing is left to detect. -->
          <SubTree ID="AreaEmpty" name="empty" source="{source}" detect_error="{detect_error}"/>
        </Sequence>
      </RetryUntilSuccessful>
    </Sequence>
  </BehaviorTree>

  <!-- SUCCESS when DetectGrasps finds nothing on {source} (no object, no grasp) with the arm home (a blocked arm cannot look) -->
  <BehaviorTree ID="AreaEmpty">
    <Sequence>
      <ArmFree/>
      <MoveArm goal="home"/>
      <RegisterCloud source="auto" over="{source}" cloud="{cloud}"/>
      <Inverter>
        <DetectGrasps cloud="{cloud}" support="{source}" grasps="{grasps}" error_code="{detect_error}"/>
      </Inverter>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="PickOne">
      <input_port name="source" default="floor">where the object lies: floor or basket</input_port>
      <input_port name="destination" default="basket">where it goes: basket or bin</input_port>
      <output_port name="attempt">the attempt's class (with the world's ground truth)</output_port>
      <output_port name="detect_error">the last DetectGrasps' error code (204 NO_OBJECTS: the look found nothing)</output_port>
    </SubTree>
    <SubTree ID="ClearArea">
      <input_port name="source" default="floor">where the objects lie: floor or basket</input_port>
      <input_port name="destination" default="basket">where they go: basket or bin</input_port>
      <input_port name="max_picks" default="30">objects to deliver at most (attempts: at most max_picks x max_failures)</input_port>
      <input_port name="max_failures" default="3">attempts in a row that may fail before a round ends with a look</input_port>
      <input_port name="max_rounds" default="3">rounds (picks, then a readjust and a look) at most before the area is given up while objects are seen</input_port>
      <input_port name="readjust_target" default="objects">what the readjust between rounds turns the base toward: objects (at the pick point) or bin (at the drop point)</input_port>
      <output_port name="attempt">the last attempt's class (with the world's ground truth)</output_port>
    </SubTree>
    <SubTree ID="AreaEmpty">
      <input_port name="source" default="floor">where to look: floor or basket</input_port>
      <output_port name="detect_error">the look's DetectGrasps error code (204 NO_OBJECTS: nothing there)</output_port>
    </SubTree>
  </TreeNodesModel>
</root>
