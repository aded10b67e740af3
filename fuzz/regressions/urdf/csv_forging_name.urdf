<robot name="r"><link name="a"/><link name="b"/><joint name="neck,tilt&#10;9,9" type="fixed"><parent link="a"/><child link="b"/></joint></robot>
