<annotation>
  <filename>00016.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>badminton</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>166</xmin>
      <ymin>137</ymin>
      <xmax>220</xmax>
      <ymax>178</ymax>
    </bndbox>
    <index>1</index>
    <father>
      <num>2</num>
    </father>
    <children />
  </object>
  <object>
    <name>knife</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>191</xmin>
      <ymin>74</ymin>
      <xmax>239</xmax>
      <ymax>180</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children>
      <num>1</num>
    </children>
  </object>
  <object>
    <name>apple</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>78</xmin>
      <ymin>71</ymin>
      <xmax>125</xmax>
      <ymax>117</ymax>
    </bndbox>
    <index>3</index>
    <father />
    <children />
  </object>
  <object>
    <name>cans</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>146</xmin>
      <ymin>81</ymin>
      <xmax>204</xmax>
      <ymax>149</ymax>
    </bndbox>
    <index>4</index>
    <father />
    <children />
  </object>
</annotation>
