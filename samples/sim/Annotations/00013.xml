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
      <xmax>283</xmax>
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
      <xmin>149</xmin>
      <ymin>101</ymin>
      <xmax>257</xmax>
      <ymax>177</ymax>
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
      <xmin>158</xmin>
      <ymin>52</ymin>
      <xmax>220</xmax>
      <ymax>127</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
  <object>
    <name>screwdriver</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>24</xmin>
      <ymin>129</ymin>
      <xmax>133</xmax>
      <ymax>148</ymax>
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
      <xmax>241</xmax>
      <ymax>28</ymax>
    </bndbox>
    <index>5</index>
    <father />
    <children />
  </object>
</annotation>
