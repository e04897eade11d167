<annotation>
  <filename>00020.jpg</filename>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <object>
    <name>stapler</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>147</xmin>
      <ymin>53</ymin>
      <xmax>197</xmax>
      <ymax>125</ymax>
    </bndbox>
    <index>1</index>
    <father />
    <children />
  </object>
  <object>
    <name>wrench</name>
    <difficult>0</difficult>
    <bndbox>
      <xmin>162</xmin>
      <ymin>48</ymin>
      <xmax>219</xmax>
      <ymax>123</ymax>
    </bndbox>
    <index>2</index>
    <father />
    <children />
  </object>
</annotation>
