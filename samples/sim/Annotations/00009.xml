<annotation>
  <filename>00009.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>pen</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>175</xmin>
      <ymin>109</ymin>
      <xmax>191</xmax>
      <ymax>155</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>bottle</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>74</xmin>
      <ymin>1</ymin>
      <xmax>137</xmax>
      <ymax>115</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>wrench</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>123</xmin>
      <ymin>105</ymin>
      <xmax>224</xmax>
      <ymax>171</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children>
      <num>4</num>
    </children>
  </object>
  <object>
    <name>shaver</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>129</xmin>
      <ymin>75</ymin>
      <xmax>213</xmax>
      <ymax>155</ymax>
    </bndbox>
    <index>4</index>
    <father>
      <num>3</num>
    </father>
    <children />
  </object>
  <object>
    <name>screwdriver</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>58</xmin>
      <ymin>59</ymin>
      <xmax>95</xmax>
      <ymax>136</ymax>
    </bndbox>
    <index>5</index>
    <father />
    <children />
  </object>
  <object>
    <name>umbrella</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>30</xmin>
      <ymin>1</ymin>
      <xmax>140</xmax>
      <ymax>71</ymax>
    </bndbox>
    <index>6</index>
    <father />
    <children />
  </object>
</annotation>
