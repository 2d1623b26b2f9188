<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="x"/>
    <float name="fov" value="75.0"/>
    <transform name="to_world"><lookat origin="7.8500000000000005, 1.5, 0.3" target="3.6, 0.9, 3.2" up="0.0, 1.0, 0.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj" id="walls"><string name="filename" value="walls.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf></shape>
  <shape type="obj" id="floor"><string name="filename" value="floor.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.45, 0.38, 0.3"/></bsdf></shape>
  <shape type="obj" id="boxes"><string name="filename" value="boxes.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.5"/></bsdf></shape>
  <shape type="obj" id="red"><string name="filename" value="red.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.63, 0.08, 0.06"/></bsdf></shape>
  <shape type="obj" id="sphere"><string name="filename" value="sphere.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.55"/></bsdf></shape>
  <shape type="obj" id="light"><string name="filename" value="light.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf><emitter type="area"><rgb name="radiance" value="30.0, 28.0, 24.0"/></emitter></shape>
</scene>
