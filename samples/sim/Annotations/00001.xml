<annotation>
  <filename>00001.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>paper</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>134</xmin>
      <ymin>118</ymin>
      <xmax>226</xmax>
      <ymax>178</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children>
      <num>3</num>
    </children>
  </object>
  <object>
    <name>cans</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>88</xmin>
      <ymin>28</ymin>
      <xmax>140</xmax>
      <ymax>101</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>wrist developer</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>165</xmin>
      <ymin>67</ymin>
      <xmax>218</xmax>
      <ymax>133</ymax>
    </bndbox>
    <index>3</index>
    <father>
      <num>1</num>
    </father>
    <children />
  </object>
</annotation>
