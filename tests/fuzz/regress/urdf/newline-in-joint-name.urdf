<robot name='r'><link name='a'/><link name='b'/><joint name='x&#10;[2J' type='floating'><parent link='a'/><child link='b'/></joint></robot>
