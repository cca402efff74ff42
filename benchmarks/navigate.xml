<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="NavigateOnly">
  <!-- The navigation benchmark's tree: drive to {goal} on the prior map, nothing else (no readjust) -->
  <BehaviorTree ID="NavigateOnly">
    <Navigate goal="{goal}" plans="{plans}" plan_reasons="{plan_reasons}"/>
  </BehaviorTree>
</root>
