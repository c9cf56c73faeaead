<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS configuration of a tandemd client on the daemon's machine (README "DDS interface"). tandemd
     (server/tandem_dds_profiles.xml) listens on 127.0.0.1 only and never uses multicast, so a foreign participant
     must do the same: the loopback interface, no multicast, unicast discovery to 127.0.0.1. tandemd probes
     participant indices 0-31 on 127.0.0.1 (maxInitialPeersRange 32); the same range here lets each side find the
     other whichever started first. Fast DDS's shared-memory transport is its own: Cyclone talks to it over UDP. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- Artifact chunks are 1 MiB: room for a whole one, as tandemd's UDP transport has (4 MiB buffers). -->
      <SocketReceiveBufferSize min="4MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
