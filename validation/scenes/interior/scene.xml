<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="x"/>
    <float name="fov" value="75.0"/>
    <transform name="to_world"><lookat origin="0.4, 2.2, 0.4" target="7.0, 1.0, 5.0" up="0.0, 1.0, 0.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj" id="white_wall"><string name="filename" value="white_wall.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf></shape>
  <shape type="obj" id="floor"><string name="filename" value="floor.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.42, 0.4, 0.38"/></bsdf></shape>
  <shape type="obj" id="wood"><string name="filename" value="wood.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.35, 0.2"/></bsdf></shape>
  <shape type="obj" id="leaf"><string name="filename" value="leaf.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.12, 0.38, 0.08"/></bsdf></shape>
  <shape type="obj" id="grey_stone"><string name="filename" value="grey_stone.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.5"/></bsdf></shape>
  <shape type="obj" id="ceramic"><string name="filename" value="ceramic.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.72, 0.65"/></bsdf></shape>
  <shape type="obj" id="terracotta"><string name="filename" value="terracotta.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.55, 0.3, 0.2"/></bsdf></shape>
  <shape type="obj" id="light"><string name="filename" value="light.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf><emitter type="area"><rgb name="radiance" value="20.0, 20.0, 20.0"/></emitter></shape>
</scene>
