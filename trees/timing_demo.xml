<?xml version="1.0" encoding="UTF-8"?>
<!-- A tree of BT.CPP built-ins only (it needs no world): subtrees with remapped ports, simulated-time
     waits, a timeout and a bounded retry. `autotrans run timing_demo` takes 1.55 simulated seconds. -->
<root BTCPP_format="4" main_tree_to_execute="TimingDemo">
  <!-- Built-ins only: two waits through a shared subtree, a timeout that holds, a retry that gives up -->
  <BehaviorTree ID="TimingDemo">
    <Sequence>
      <SetBlackboard value="400" output_key="short_wait"/>
      <SubTree ID="Wait" name="first_wait" msec="{short_wait}"/>
      <SubTree ID="Wait" name="second_wait" msec="600"/>
      <Timeout msec="1000">
        <Delay delay_msec="550">
          <AlwaysSuccess name="after_delay"/>
        </Delay>
      </Timeout>
      <ForceSuccess>
        <RetryUntilSuccessful num_attempts="3">
          <AlwaysFailure name="never_works"/>
        </RetryUntilSuccessful>
      </ForceSuccess>
    </Sequence>
  </BehaviorTree>

  <!-- Wait msec simulated milliseconds -->
  <BehaviorTree ID="Wait">
    <Sleep msec="{msec}"/>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="Wait">
      <input_port name="msec" default="100">simulated milliseconds to wait</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
