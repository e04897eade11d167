<annotation>
  <filename>00004.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>cans</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>51</xmin>
      <ymin>68</ymin>
      <xmax>116</xmax>
      <ymax>145</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>banana</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>10</xmin>
      <ymin>70</ymin>
      <xmax>63</xmax>
      <ymax>103</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>bottle</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>164</xmin>
      <ymin>1</ymin>
      <xmax>223</xmax>
      <ymax>121</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
</annotation>
