<annotation>
  <filename>00013.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>remote controller</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>166</xmin>
      <ymin>125</ymin>
      <xmax>282</xmax>
      <ymax>177</ymax>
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
      <xmin>147</xmin>
      <ymin>102</ymin>
      <xmax>258</xmax>
      <ymax>174</ymax>
    </bndbox>
    <index>2</index>
    <father>
      <num>1</num>
    </father>
    <children />
  </object>
  <object>
    <name>cans</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>157</xmin>
      <ymin>52</ymin>
      <xmax>218</xmax>
      <ymax>128</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
  <object>
    <name>screwdriver</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>1</xmin>
      <ymin>108</ymin>
      <xmax>45</xmax>
      <ymax>188</ymax>
    </bndbox>
    <index>4</index>
    <father />
    <children />
  </object>
  <object>
    <name>umbrella</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>178</xmin>
      <ymin>1</ymin>
      <xmax>240</xmax>
      <ymax>28</ymax>
    </bndbox>
    <index>5</index>
    <father />
    <children />
  </object>
</annotation>
