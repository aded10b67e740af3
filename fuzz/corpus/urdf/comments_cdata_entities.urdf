<?xml version='1.0' encoding='UTF-8'?>
<!-- a comment with <link name="x"> inside -->
<!DOCTYPE robot>
<robot name="r&amp;d">
  <link name="a"><visual><geometry><box size="1 1 1"/></geometry></visual></link>
  <link name="b"><![CDATA[ <joint> ]]></link>
  <joint name="j" type="fixed"><parent link='a'/><child link=b /><origin xyz="1e9 -1e9 &#48;"/></joint>
</robot>
