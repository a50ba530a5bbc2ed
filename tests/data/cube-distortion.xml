<?xml version="1.0"?>
<!-- ViSP's mbt/cube intrinsics (mbt/cube.xml) with a radial distortion made up for the tests:
     kud = -0.05 (barrel); kdu = 0.05292 is kud's inverse fitted by least squares over the
     640x480 image (0.41 px at worst; kdu = -kud, the first-order inverse, is 0.99 px off). -->
<root>
  <camera>
    <name>cube</name>
    <image_width>640</image_width>
    <image_height>480</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>547.7367575</px>
      <py>542.0744058</py>
      <u0>338.7036994</u0>
      <v0>234.5083345</v0>
    </model>
    <model>
      <type>perspectiveProjWithDistortion</type>
      <px>547.7367575</px>
      <py>542.0744058</py>
      <u0>338.7036994</u0>
      <v0>234.5083345</v0>
      <kud>-0.05</kud>
      <kdu>0.05292</kdu>
    </model>
  </camera>
</root>
