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
      <xmin>52</xmin>
      <ymin>65</ymin>
      <xmax>116</xmax>
      <ymax>142</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>banana</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>24</xmin>
      <ymin>78</ymin>
      <xmax>116</xmax>
      <ymax>104</ymax>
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
