<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="x"/>
    <float name="fov" value="80.0"/>
    <transform name="to_world"><lookat origin="4.8, 1.5, 3.8" target="1.0, 1.2, 0.6" up="0.0, 1.0, 0.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj" id="walls"><string name="filename" value="walls.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf></shape>
  <shape type="obj" id="ceiling"><string name="filename" value="ceiling.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf></shape>
  <shape type="obj" id="floor"><string name="filename" value="floor.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.45, 0.38, 0.3"/></bsdf></shape>
  <shape type="obj" id="wood"><string name="filename" value="wood.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.33, 0.18"/></bsdf></shape>
  <shape type="obj" id="stone"><string name="filename" value="stone.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.58, 0.52"/></bsdf></shape>
  <shape type="obj" id="light"><string name="filename" value="light.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf><emitter type="area"><rgb name="radiance" value="40.0, 36.0, 30.0"/></emitter></shape>
</scene>
