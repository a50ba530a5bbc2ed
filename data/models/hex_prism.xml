<?xml version="1.0"?>
<!-- Edge-tracker settings for hex_prism.cao (ViSP vpMbGenericTracker XML). The camera block is
     a placeholder: the scenario's intrinsics are set after loading this file. Faces seen at
     more than 70° from their normal are not tracked (their slivers give ambiguous edges). -->
<conf>
  <ecm>
    <mask>
      <size>5</size>
      <nb_mask>180</nb_mask>
    </mask>
    <range>
      <tracking>7</tracking>
    </range>
    <contrast>
      <edge_threshold>5000</edge_threshold>
      <mu1>0.5</mu1>
      <mu2>0.5</mu2>
    </contrast>
    <sample>
      <step>4</step>
    </sample>
  </ecm>
  <camera>
    <u0>320</u0>
    <v0>240</v0>
    <px>800</px>
    <py>800</py>
  </camera>
  <face>
    <angle_appear>70</angle_appear>
    <angle_disappear>75</angle_disappear>
    <near_clipping>0.05</near_clipping>
    <far_clipping>3.0</far_clipping>
    <fov_clipping>0</fov_clipping>
  </face>
</conf>
