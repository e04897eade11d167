<annotation>
  <filename>00007.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>knife</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>193</xmin>
      <ymin>84</ymin>
      <xmax>310</xmax>
      <ymax>140</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>stapler</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>93</xmin>
      <ymin>101</ymin>
      <xmax>165</xmax>
      <ymax>191</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
</annotation>
