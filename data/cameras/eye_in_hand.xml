<?xml version="1.0"?>
<!-- The eye_in_hand camera of the scenarios in data/scenarios (vpXmlParserCamera format): what
     `cservo track` and `cservo landmark` take as their camera for streams of these scenarios. -->
<root>
  <camera>
    <name>eye_in_hand</name>
    <image_width>640</image_width>
    <image_height>480</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>800.0</px>
      <py>795.0</py>
      <u0>325.0</u0>
      <v0>236.0</v0>
    </model>
  </camera>
</root>
