<!-- Written in the shape of Nav2's navigator trees (its node IDs), for testing refusal. -->
<root BTCPP_format="4" main_tree_to_execute="NavigateWithReplanning">
  <BehaviorTree ID="NavigateWithReplanning">
    <PipelineSequence name="NavigateWithReplanning">
      <ControllerSelector selected_controller="{selected_controller}" default_controller="FollowPath"/>
      <PlannerSelector selected_planner="{selected_planner}" default_planner="GridBased"/>
      <RateController hz="1.0">
        <ComputePathToPose goal="{goal}" path="{path}" planner_id="{selected_planner}"/>
      </RateController>
      <RecoveryNode number_of_retries="1">
        <FollowPath path="{path}" controller_id="{selected_controller}"/>
        <ClearEntireCostmap service_name="local_costmap/clear_entirely_local_costmap"/>
      </RecoveryNode>
      <RateController hz="0.5">
        <ComputePathToPose goal="{goal}" path="{path}" planner_id="{selected_planner}"/>
      </RateController>
    </PipelineSequence>
  </BehaviorTree>
</root>
