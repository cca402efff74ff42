<root BTCPP_format="4">
  <BehaviorTree ID="WaitFor">
    <Sleep msec="{msec}"/>
  </BehaviorTree>
</root>
