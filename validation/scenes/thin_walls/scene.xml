<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="x"/>
    <float name="fov" value="75.0"/>
    <transform name="to_world"><lookat origin="5.8, 1.6, 3.8" target="2.0, 1.0, 1.2" up="0.0, 1.0, 0.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj" id="walls"><string name="filename" value="walls.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf></shape>
  <shape type="obj" id="floor"><string name="filename" value="floor.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.45, 0.38, 0.3"/></bsdf></shape>
  <shape type="obj" id="partition"><string name="filename" value="partition.obj"/><boolean name="face_normals" value="true"/><bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.68, 0.6"/></bsdf></bsdf></shape>
  <shape type="obj" id="grey"><string name="filename" value="grey.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.5"/></bsdf></shape>
  <shape type="obj" id="light"><string name="filename" value="light.obj"/><boolean name="face_normals" value="true"/><bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf><emitter type="area"><rgb name="radiance" value="25.0, 25.0, 25.0"/></emitter></shape>
</scene>
