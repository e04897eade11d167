<annotation>
  <filename>00006.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>knife</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>156</xmin>
      <ymin>66</ymin>
      <xmax>241</xmax>
      <ymax>141</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>bottle</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>167</xmin>
      <ymin>108</ymin>
      <xmax>222</xmax>
      <ymax>241</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>umbrella</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>220</xmin>
      <ymin>193</ymin>
      <xmax>321</xmax>
      <ymax>232</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
</annotation>
