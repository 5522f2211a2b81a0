<?xml version="1.0" encoding="UTF-8"?>
<!--
  SROS2 access-control policy of the ROV loop (issue #4). In Enforce mode everything not
  allowed here is denied:
    * only the controller enclave may publish rov/wrench (the plant / thruster side may only
      subscribe to it);
    * only the tuning enclave may call the controller's parameter services and ~/arm;
      the plant, the reference and the monitor cannot.
  Generate the keystore and every enclave below with
    ros2 security generate_artifacts -k keys -p config/sros2/rov_policy.xml
  and start each node with its enclave: ros-args enclave /rov/controller and so on
  (see config/sros2/README.md).
-->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/rov/controller">
      <profiles>
        <profile ns="/" node="adaptive_controller">
          <topics subscribe="ALLOW">
            <topic>rov/odometry</topic>
            <topic>rov/reference/window</topic>
            <topic>clock</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>rov/wrench</topic>
            <topic>rov/controller/state</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
          </topics>
          <topics publish="ALLOW" subscribe="ALLOW">
            <topic>parameter_events</topic>
          </topics>
          <!-- served by the controller; the callers are restricted by their own enclaves -->
          <services reply="ALLOW">
            <service>/adaptive_controller/arm</service>
            <service>/adaptive_controller/describe_parameters</service>
            <service>/adaptive_controller/get_parameter_types</service>
            <service>/adaptive_controller/get_parameters</service>
            <service>/adaptive_controller/list_parameters</service>
            <service>/adaptive_controller/set_parameters</service>
            <service>/adaptive_controller/set_parameters_atomically</service>
            <service>/adaptive_controller/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </enclave>

    <enclave path="/rov/plant">
      <profiles>
        <profile ns="/" node="plant_sim">
          <topics subscribe="ALLOW">
            <topic>rov/wrench</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>rov/odometry</topic>
            <topic>rov/plant/odometry</topic>
            <topic>rov/odometry/ground_truth</topic>
            <topic>clock</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
          </topics>
          <topics publish="ALLOW" subscribe="ALLOW">
            <topic>parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>/plant_sim/describe_parameters</service>
            <service>/plant_sim/get_parameter_types</service>
            <service>/plant_sim/get_parameters</service>
            <service>/plant_sim/list_parameters</service>
            <service>/plant_sim/set_parameters</service>
            <service>/plant_sim/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>

    <enclave path="/rov/reference">
      <profiles>
        <profile ns="/" node="reference_path">
          <topics subscribe="ALLOW">
            <topic>clock</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>rov/reference</topic>
            <topic>rov/reference/window</topic>
            <topic>rov/reference/path</topic>
            <topic>rosout</topic>
          </topics>
          <topics publish="ALLOW" subscribe="ALLOW">
            <topic>parameter_events</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>

    <!-- read-only observers: rov-mission's monitor, recorders -->
    <enclave path="/rov/monitor">
      <profiles>
        <profile ns="/" node="mission_monitor">
          <topics subscribe="ALLOW">
            <topic>rov/reference</topic>
            <topic>rov/wrench</topic>
            <topic>rov/controller/state</topic>
            <topic>rov/odometry/ground_truth</topic>
            <topic>diagnostics</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>rosout</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>

    <!-- the only enclave allowed to tune and re-arm the controller; start the tool as
         node tuning_console in this enclave -->
    <enclave path="/rov/tuning">
      <profiles>
        <profile ns="/" node="tuning_console">
          <services request="ALLOW">
            <service>/adaptive_controller/arm</service>
            <service>/adaptive_controller/describe_parameters</service>
            <service>/adaptive_controller/get_parameter_types</service>
            <service>/adaptive_controller/get_parameters</service>
            <service>/adaptive_controller/list_parameters</service>
            <service>/adaptive_controller/set_parameters</service>
            <service>/adaptive_controller/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>diagnostics</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>rosout</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
