<annotation>
  <filename>00003.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>toothpaste</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>76</xmin>
      <ymin>71</ymin>
      <xmax>167</xmax>
      <ymax>129</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>box</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>85</xmin>
      <ymin>15</ymin>
      <xmax>168</xmax>
      <ymax>80</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
  <object>
    <name>wrist developer</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>113</xmin>
      <ymin>1</ymin>
      <xmax>170</xmax>
      <ymax>22</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
  <object>
    <name>headset</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>185</xmin>
      <ymin>73</ymin>
      <xmax>286</xmax>
      <ymax>194</ymax>
    </bndbox>
    <index>4</index>
    <father />
    <children />
  </object>
</annotation>
