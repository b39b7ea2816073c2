<?xml version="1.0" encoding="UTF-8"?>
<!-- Neptus payload parameters of the Kelpie vehicle {{ID}}: what Neptus's plan editor offers per
     maneuver and puts into its start actions. Written by Kelpie's gateway (docs/neptus.md). -->
<config format="1" system="{{ID}}" i18n="en_US">
  <section name="Sidescan" name-i18n="Sidescan">
    <param name="Active">
      <name-i18n>Active</name-i18n>
      <type>boolean</type>
      <visibility>user</visibility>
      <scope>maneuver</scope>
      <default>false</default>
      <units/>
      <desc>Run the sidescan on the legs of this maneuver (the waypoint's sensors in Kelpie)</desc>
    </param>
  </section>
  <section name="Camera" name-i18n="Camera">
    <param name="Active">
      <name-i18n>Active</name-i18n>
      <type>boolean</type>
      <visibility>user</visibility>
      <scope>maneuver</scope>
      <default>false</default>
      <units/>
      <desc>Run the camera on the legs of this maneuver</desc>
    </param>
  </section>
</config>
