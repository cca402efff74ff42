<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="ThreeGoals">
  <!-- Three goals in a row through the dock world's streets, each with its own plan count (tests/navigation) -->
  <BehaviorTree ID="ThreeGoals">
    <Sequence>
      <Navigate name="to_street" goal="{goal_1}" plans="{plans_1}" plan_reasons="{reasons_1}"/>
      <Navigate name="along_street" goal="{goal_2}" plans="{plans_2}" plan_reasons="{reasons_2}"/>
      <Navigate name="into_yard" goal="{goal_3}" plans="{plans_3}" plan_reasons="{reasons_3}"/>
    </Sequence>
  </BehaviorTree>
</root>
