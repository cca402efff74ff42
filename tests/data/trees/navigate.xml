<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="NavigateOnly">
  <!-- One Navigate to {goal}, without the readjust (tests/navigation) -->
  <BehaviorTree ID="NavigateOnly">
    <Navigate name="navigate" goal="{goal}" plans="{plans}" plan_reasons="{plan_reasons}"/>
  </BehaviorTree>
</root>
