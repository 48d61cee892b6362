<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS configuration for reading the Punctual data space from another vendor
  (idl/README.md, "Reading Punctual from another vendor"). Use it with
    CYCLONEDDS_URI=file:///path/to/cyclonedds.xml
  The project's interop test (tests/dds/InteropTest.cpp) runs its Cyclone reader with this
  very file, so it is known to discover and read our Fast DDS participants.

  As shipped it is for one host (a dashboard beside the service, the test): loopback only.
  On a network, replace 127.0.0.1 in NetworkInterface and Peers with this host's address
  and one Peer per host running Punctual participants (the service, the agents).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <!-- Cyclone does not use multicast on the loopback interface, and many robot
           networks (Wi-Fi, containers, VPNs) do not carry it either: discovery goes to
           the unicast peers below. -->
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Unicast discovery sends participant announcements (SPDP) to the peers' well-known
           ports, one per participant index; "auto" gives this participant an index of its
           own, and MaxAutoParticipantIndex is how many indices per peer are tried: enough
           for the service, a dashboard and the agents of one host. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <!-- Where multicast does not carry (across hosts on most robot networks), a Fast DDS
           participant that starts after this reader (an agent with a new task, a restarted
           service) announces itself to a multicast group this reader never hears: the
           reader learns of it only when its own periodic announcement to the peers reaches
           it and is answered. Cyclone re-announces every 8 s by default (its trace here:
           SPDPInterval 30 s, capped by the 10 s lease), so an agent that lives a few
           seconds could come and go unseen. One second bounds that delay; the cost is one
           small datagram per peer port per second. (On one host Fast DDS's multicast
           announcements reach this reader anyway: the interop test sees a late participant
           within about 0.1 s.) -->
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
