<?xml version="1.0"?>
<!-- uav-replan dialect: health-triggered replanning between the onboard agent and the GCS.
     Message ids 65000-65009 are ours. They lie outside every range the allocation comments in
     MAVLink's all.xml hand out or reserve (the highest ends at 60099), are defined by no XML
     shipped with pymavlink 2.4.50, and fit uint16 message_id fields such as MESSAGE_INTERVAL's
     (tests/missions/mavlink/test_uav_replan_xml.py checks all three). See docs/dialect.md. -->
<mavlink>
  <include>common.xml</include>
  <version>1</version>
  <dialect>0</dialect>
  <enums>
    <enum name="UAV_REPLAN_FAULT_TYPE">
      <description>Why the agent asks for a replan. fault_magnitude is read per type.</description>
      <entry value="0" name="UAV_REPLAN_FAULT_NONE">
        <description>No fault: the estimates alone fall short of the remaining mission plus margin. fault_magnitude is 0.</description>
      </entry>
      <entry value="1" name="UAV_REPLAN_FAULT_CELL_LOSS">
        <description>Battery cell loss. fault_magnitude: number of cells lost.</description>
      </entry>
      <entry value="2" name="UAV_REPLAN_FAULT_PARASITIC_LOAD">
        <description>Parasitic electrical load. fault_magnitude: extra current in A.</description>
      </entry>
      <entry value="3" name="UAV_REPLAN_FAULT_SPEED_LOSS">
        <description>Loss of achievable speed. fault_magnitude: fraction lost, 0..1.</description>
      </entry>
      <entry value="4" name="UAV_REPLAN_FAULT_RUL_SHORT">
        <description>Remaining useful life shorter than the remaining mission needs. fault_magnitude: shortfall in s.</description>
      </entry>
    </enum>
    <enum name="UAV_REPLAN_STATE">
      <description>Progress of one replan request, as the GCS reports it.</description>
      <entry value="0" name="UAV_REPLAN_STATE_RECEIVED">
        <description>The request arrived and will be planned.</description>
      </entry>
      <entry value="1" name="UAV_REPLAN_STATE_PLANNING">
        <description>The planner is running (sent periodically as a keep-alive).</description>
      </entry>
      <entry value="2" name="UAV_REPLAN_STATE_UPLOADED">
        <description>A new mission is on the vehicle; item_count and mission_crc32 describe it as uploaded.</description>
      </entry>
      <entry value="3" name="UAV_REPLAN_STATE_NO_PLAN">
        <description>No feasible plan within the limits; reason says why.</description>
      </entry>
      <entry value="4" name="UAV_REPLAN_STATE_REFUSED">
        <description>The request was not planned at all; reason says why.</description>
      </entry>
    </enum>
    <enum name="UAV_REPLAN_REASON">
      <description>Why a replan ended without an uploaded mission (NONE otherwise).</description>
      <entry value="0" name="UAV_REPLAN_REASON_NONE">
        <description>No error.</description>
      </entry>
      <entry value="1" name="UAV_REPLAN_REASON_INFEASIBLE">
        <description>Not even the way back to base fits the remaining limits.</description>
      </entry>
      <entry value="2" name="UAV_REPLAN_REASON_DEADLINE">
        <description>The planner found nothing feasible before its deadline.</description>
      </entry>
      <entry value="3" name="UAV_REPLAN_REASON_UPLOAD_FAILED">
        <description>A plan was found but the mission upload failed.</description>
      </entry>
      <entry value="4" name="UAV_REPLAN_REASON_BUSY">
        <description>Another request for this vehicle is being planned.</description>
      </entry>
      <entry value="5" name="UAV_REPLAN_REASON_BAD_REQUEST">
        <description>The request has out-of-range or non-finite fields.</description>
      </entry>
      <entry value="6" name="UAV_REPLAN_REASON_NO_MISSION">
        <description>The GCS holds no original mission for this vehicle.</description>
      </entry>
      <entry value="7" name="UAV_REPLAN_REASON_STALE_REQUEST">
        <description>The request id is older than one already handled.</description>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="65000" name="REPLAN_REQUEST">
      <description>Agent to GCS: the vehicle holds and asks for a new mission within these limits. Sent again with the same request_id until a REPLAN_STATUS with that id arrives.</description>
      <field type="uint8_t" name="target_system">System ID of the GCS (0 for broadcast).</field>
      <field type="uint8_t" name="target_component">Component ID of the GCS (0 for broadcast).</field>
      <field type="uint16_t" name="request_id">Increases by one for every new request of this vehicle; repeats keep it.</field>
      <field type="uint32_t" name="time_boot_ms" units="ms">Vehicle time (time since boot) at which the estimates hold.</field>
      <field type="int32_t" name="lat_deg_e7" units="degE7">Latitude (WGS84) of the hold position.</field>
      <field type="int32_t" name="lon_deg_e7" units="degE7">Longitude (WGS84) of the hold position.</field>
      <field type="float" name="alt_amsl_m" units="m">Altitude (AMSL) of the hold position.</field>
      <field type="uint16_t" name="next_seq">Seq of the mission item the vehicle would fly to next.</field>
      <field type="float" name="remaining_distance_m" units="m">Estimated distance the vehicle can still fly.</field>
      <field type="float" name="remaining_distance_std_m" units="m">Standard deviation of remaining_distance_m.</field>
      <field type="float" name="remaining_flight_time_s" units="s">Estimated flight time left (remaining useful life).</field>
      <field type="float" name="remaining_flight_time_std_s" units="s">Standard deviation of remaining_flight_time_s.</field>
      <field type="float" name="remaining_energy_wh" units="Wh">Estimated usable battery energy left.</field>
      <field type="float" name="remaining_energy_std_wh" units="Wh">Standard deviation of remaining_energy_wh.</field>
      <field type="uint8_t" name="fault_type" enum="UAV_REPLAN_FAULT_TYPE">Detected fault, if any.</field>
      <field type="float" name="fault_magnitude">Size of the fault, in the unit its UAV_REPLAN_FAULT_TYPE entry names.</field>
      <field type="float" name="wind_north_m_s" units="m/s">Estimated wind towards north.</field>
      <field type="float" name="wind_east_m_s" units="m/s">Estimated wind towards east.</field>
      <field type="float" name="speed_factor">Achievable fraction of the planned cruise speed (1 = nominal).</field>
      <field type="float" name="parasitic_power_w" units="W">Estimated extra electrical power drawn besides propulsion.</field>
    </message>
    <message id="65001" name="REPLAN_STATUS">
      <description>GCS to agent: progress and outcome of the REPLAN_REQUEST with the same request_id. The GCS never changes the flight mode.</description>
      <field type="uint8_t" name="target_system">System ID of the vehicle.</field>
      <field type="uint8_t" name="target_component">Component ID of the agent.</field>
      <field type="uint16_t" name="request_id">request_id of the REPLAN_REQUEST this answers.</field>
      <field type="uint8_t" name="state" enum="UAV_REPLAN_STATE">Where the request stands.</field>
      <field type="uint16_t" name="item_count">UPLOADED: number of mission items uploaded; PLANNING: number of items of the planned mission once its upload has begun (0 before); 0 otherwise.</field>
      <field type="uint32_t" name="mission_crc32">UPLOADED: CRC32 of what the autopilot keeps of the items uploaded (missions.items.rows_crc32, per flavour); 0 otherwise.</field>
      <field type="float" name="reward">UPLOADED: total reward of the plan; NaN otherwise.</field>
      <field type="uint8_t" name="reason" enum="UAV_REPLAN_REASON">Why there is no plan (NONE when uploaded or in progress).</field>
    </message>
    <message id="65002" name="LEG_BUDGETS">
      <description>GCS to agent, before departure: the expected time and energy of each leg of the uploaded mission, in chunks. Leg k ends at mission item seq k: the flight from item k-1 (from the launch point for k = 0) plus the dwell at item k; items without a position have 0.</description>
      <field type="uint8_t" name="target_system">System ID of the vehicle.</field>
      <field type="uint8_t" name="target_component">Component ID of the agent.</field>
      <field type="uint32_t" name="mission_crc32">CRC32 (missions.items.rows_crc32, per flavour) of the mission these legs belong to.</field>
      <field type="uint16_t" name="total_legs">Number of legs of the whole mission (its item count).</field>
      <field type="uint16_t" name="leg_index_start">Index of the first leg in this chunk.</field>
      <field type="uint8_t" name="count">Number of valid entries in time_s and energy_wh (at most 20); the rest are 0.</field>
      <field type="float" name="margin">Safety margin the plan was made with, as a fraction of the budgets (0.2 = 20 %).</field>
      <field type="float[20]" name="time_s" units="s">Expected time of legs leg_index_start .. leg_index_start + count - 1.</field>
      <field type="float[20]" name="energy_wh" units="Wh">Expected energy of the same legs.</field>
    </message>
    <message id="65003" name="LEG_BUDGETS_ACK">
      <description>Agent to GCS: how much of the LEG_BUDGETS of a mission has arrived, so the GCS resends what is missing.</description>
      <field type="uint8_t" name="target_system">System ID of the GCS.</field>
      <field type="uint8_t" name="target_component">Component ID of the GCS.</field>
      <field type="uint32_t" name="mission_crc32">mission_crc32 of the LEG_BUDGETS acknowledged.</field>
      <field type="uint16_t" name="total_legs">total_legs of that mission.</field>
      <field type="uint16_t" name="next_leg_index">First leg not yet received; equal to total_legs when all have arrived.</field>
    </message>
  </messages>
</mavlink>
