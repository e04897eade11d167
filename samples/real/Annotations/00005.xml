<annotation>
  <filename>00005.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>wallet</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>97</xmin>
      <ymin>99</ymin>
      <xmax>180</xmax>
      <ymax>170</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children>
      <num>3</num>
    </children>
  </object>
  <object>
    <name>pliers</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>151</xmin>
      <ymin>57</ymin>
      <xmax>236</xmax>
      <ymax>98</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>watch</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>99</xmin>
      <ymin>70</ymin>
      <xmax>158</xmax>
      <ymax>167</ymax>
    </bndbox>
    <index>3</index>
    <father>
      <num>1</num>
    </father>
    <children />
  </object>
  <object>
    <name>banana</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>170</xmin>
      <ymin>1</ymin>
      <xmax>199</xmax>
      <ymax>61</ymax>
    </bndbox>
    <index>4</index>
    <father />
    <children />
  </object>
</annotation>
