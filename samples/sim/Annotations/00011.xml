<annotation>
  <filename>00011.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>banana</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>195</xmin>
      <ymin>14</ymin>
      <xmax>233</xmax>
      <ymax>101</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children>
      <num>2</num>
    </children>
  </object>
  <object>
    <name>wrench</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>180</xmin>
      <ymin>36</ymin>
      <xmax>268</xmax>
      <ymax>63</ymax>
    </bndbox>
    <index>2</index>
    <father>
      <num>1</num>
    </father>
    <children />
  </object>
  <object>
    <name>wrist developer</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>134</xmin>
      <ymin>58</ymin>
      <xmax>196</xmax>
      <ymax>122</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
</annotation>
