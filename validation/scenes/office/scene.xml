<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="x"/>
    <float name="fov" value="72.0"/>
    <transform name="to_world"><lookat origin="0.4, 1.6, 3.4" target="2.6, 0.8, 0.6" up="0.0, 1.0, 0.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj" id="walls"><string name="filename" value="walls.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.78, 0.76, 0.72"/></bsdf></shape>
  <shape type="obj" id="floor"><string name="filename" value="floor.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.3, 0.32"/></bsdf></shape>
  <shape type="obj" id="ceiling"><string name="filename" value="ceiling.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.82, 0.82, 0.82"/></bsdf></shape>
  <shape type="obj" id="desk"><string name="filename" value="desk.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.33, 0.18"/></bsdf></shape>
  <shape type="obj" id="dark"><string name="filename" value="dark.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.12, 0.12, 0.12"/></bsdf></shape>
  <shape type="obj" id="shelf"><string name="filename" value="shelf.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.55, 0.45"/></bsdf></shape>
  <shape type="obj" id="books"><string name="filename" value="books.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.63, 0.08, 0.06"/></bsdf></shape>
  <shape type="obj" id="light"><string name="filename" value="light.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf><emitter type="area"><rgb name="radiance" value="22.0, 22.0, 21.0"/></emitter></shape>
</scene>
