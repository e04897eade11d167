<annotation>
  <filename>00008.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>towel</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>142</xmin>
      <ymin>67</ymin>
      <xmax>224</xmax>
      <ymax>122</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>card</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>104</xmin>
      <ymin>130</ymin>
      <xmax>165</xmax>
      <ymax>179</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>tape</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>46</xmin>
      <ymin>74</ymin>
      <xmax>108</xmax>
      <ymax>127</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
</annotation>
