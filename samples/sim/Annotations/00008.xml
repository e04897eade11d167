<annotation>
  <filename>00008.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>wallet</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>88</xmin>
      <ymin>60</ymin>
      <xmax>164</xmax>
      <ymax>125</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children>
      <num>3</num>
    </children>
  </object>
  <object>
    <name>badminton</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>142</xmin>
      <ymin>84</ymin>
      <xmax>185</xmax>
      <ymax>130</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>umbrella</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>86</xmin>
      <ymin>1</ymin>
      <xmax>142</xmax>
      <ymax>112</ymax>
    </bndbox>
    <index>3</index>
    <father>
      <num>1</num>
    </father>
    <children />
  </object>
  <object>
    <name>mouse</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>198</xmin>
      <ymin>51</ymin>
      <xmax>249</xmax>
      <ymax>94</ymax>
    </bndbox>
    <index>4</index>
    <father />
    <children />
  </object>
  <object>
    <name>mouse</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>167</xmin>
      <ymin>26</ymin>
      <xmax>209</xmax>
      <ymax>74</ymax>
    </bndbox>
    <index>5</index>
    <father />
    <children />
  </object>
</annotation>
