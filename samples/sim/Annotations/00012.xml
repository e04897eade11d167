<annotation>
  <filename>00012.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>remote controller</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>50</xmin>
      <ymin>115</ymin>
      <xmax>163</xmax>
      <ymax>178</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>cup</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>190</xmin>
      <ymin>106</ymin>
      <xmax>264</xmax>
      <ymax>195</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>shaver</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>165</xmin>
      <ymin>47</ymin>
      <xmax>249</xmax>
      <ymax>109</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
</annotation>
