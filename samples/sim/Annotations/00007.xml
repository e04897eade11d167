<annotation>
  <filename>00007.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>towel</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>101</xmin>
      <ymin>143</ymin>
      <xmax>162</xmax>
      <ymax>193</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children>
      <num>2</num>
    </children>
  </object>
  <object>
    <name>box</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>83</xmin>
      <ymin>92</ymin>
      <xmax>169</xmax>
      <ymax>178</ymax>
    </bndbox>
    <index>2</index>
    <father>
      <num>1</num>
    </father>
    <children />
  </object>
  <object>
    <name>shaver</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>151</xmin>
      <ymin>62</ymin>
      <xmax>230</xmax>
      <ymax>118</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
  <object>
    <name>cans</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>173</xmin>
      <ymin>118</ymin>
      <xmax>226</xmax>
      <ymax>185</ymax>
    </bndbox>
    <index>4</index>
    <father />
    <children />
  </object>
</annotation>
