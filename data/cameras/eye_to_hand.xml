<?xml version="1.0"?>
<!-- The eye_to_hand camera of the scenarios in data/scenarios (vpXmlParserCamera format): what
     `cservo track` and `cservo landmark` take as their camera for streams of these scenarios. -->
<root>
  <camera>
    <name>eye_to_hand</name>
    <image_width>640</image_width>
    <image_height>480</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>900.0</px>
      <py>900.0</py>
      <u0>318.0</u0>
      <v0>242.0</v0>
    </model>
  </camera>
</root>
