<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS library settings of the ctr nodes (ctr_sim.ros_common.dds_defaults, docs/faults.md section 4).
  Intra-process delivery is off: a writer and a reader in one process (one DDS participant) then
  talk over the shared-memory transport with the reliable protocol's flow control, so a burst beyond
  a keep-all reader's 5000 samples waits and is resent instead of being lost. Participant, topic and
  QoS settings are Fast DDS's defaults. Set FASTRTPS_DEFAULT_PROFILES_FILE to use a file of your own.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
