<annotation>
  <filename>00010.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>toothbrush</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>152</xmin>
      <ymin>81</ymin>
      <xmax>195</xmax>
      <ymax>147</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>mouse</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>142</xmin>
      <ymin>82</ymin>
      <xmax>177</xmax>
      <ymax>125</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
</annotation>
