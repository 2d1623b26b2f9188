<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="x"/>
    <float name="fov" value="70.0"/>
    <transform name="to_world"><lookat origin="0.8, 1.6, 0.2" target="1.2, 1.2, 7.0" up="0.0, 1.0, 0.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj" id="walls"><string name="filename" value="walls.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf></shape>
  <shape type="obj" id="floor"><string name="filename" value="floor.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.35, 0.32, 0.3"/></bsdf></shape>
  <shape type="obj" id="door"><string name="filename" value="door.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.33, 0.18"/></bsdf></shape>
  <shape type="obj" id="light"><string name="filename" value="light.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf><emitter type="area"><rgb name="radiance" value="12.0, 13.0, 15.0"/></emitter></shape>
</scene>
