<root BTCPP_format="4" main_tree_to_execute="Top">
  <include path="lib/wait_lib.xml"/>
  <BehaviorTree ID="Top">
    <Sequence>
      <SubTree ID="WaitFor" msec="250"/>
      <AlwaysSuccess/>
    </Sequence>
  </BehaviorTree>
</root>
