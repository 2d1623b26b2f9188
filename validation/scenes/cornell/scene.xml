<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
  <sensor type="perspective" id="camera">
    <string name="fov_axis" value="smaller"/>
    <float name="fov" value="39.3077"/>
    <transform name="to_world"><matrix value="-1.0 0.0 0.0 0.0 0.0 0.9999999403953552 0.0 0.0 0.0 0.0 -0.9999999403953552 3.9000000953674316 0.0 0.0 0.0 1.0"/></transform>
    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/><rfilter type="box"/></film>
  </sensor>
  <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/></bsdf>
  <bsdf type="diffuse" id="green"><rgb name="reflectance" value="0.105421, 0.37798, 0.076425"/></bsdf>
  <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.570068, 0.0430135, 0.0443706"/></bsdf>
  <shape type="rectangle" id="light"><transform name="to_world"><matrix value="0.22999998927116394 0.0 0.0 0.0 0.0 -8.305163667898796e-09 -0.1899999976158142 0.9900000095367432 0.0 0.1899999976158142 -8.305163667898796e-09 0.009999999776482582 0.0 0.0 0.0 1.0"/></transform><ref id="white"/><emitter type="area"><rgb name="radiance" value="18.387, 13.9873, 6.75357"/></emitter></shape>
  <shape type="rectangle" id="floor"><transform name="to_world"><matrix value="0.9999999403953552 0.0 0.0 0.0 0.0 -4.371138828673793e-08 1.0 -1.0 0.0 -1.0 -4.371138828673793e-08 0.0 0.0 0.0 0.0 1.0"/></transform><ref id="white"/></shape>
  <shape type="rectangle" id="ceiling"><transform name="to_world"><matrix value="0.9999999403953552 0.0 0.0 0.0 0.0 -4.371138828673793e-08 -1.0 1.0 0.0 1.0 -4.371138828673793e-08 0.0 0.0 0.0 0.0 1.0"/></transform><ref id="white"/></shape>
  <shape type="rectangle" id="back"><transform name="to_world"><matrix value="1.0 0.0 0.0 0.0 0.0 1.0 0.0 0.0 0.0 0.0 1.0 -1.0 0.0 0.0 0.0 1.0"/></transform><ref id="white"/></shape>
  <shape type="rectangle" id="green-wall"><transform name="to_world"><matrix value="-4.371138828673793e-08 0.0 -1.0 1.0 0.0 0.9999999403953552 0.0 0.0 1.0 0.0 -4.371138828673793e-08 0.0 0.0 0.0 0.0 1.0"/></transform><ref id="green"/></shape>
  <shape type="rectangle" id="red-wall"><transform name="to_world"><matrix value="-4.371138828673793e-08 0.0 1.0 -1.0 0.0 0.9999999403953552 0.0 0.0 -1.0 0.0 -4.371138828673793e-08 0.0 0.0 0.0 0.0 1.0"/></transform><ref id="red"/></shape>
  <shape type="cube" id="small-box"><transform name="to_world"><matrix value="0.28689146041870117 0.0 -0.08771151304244995 0.33500000834465027 0.0 0.30000001192092896 0.0 -0.699999988079071 0.08771151304244995 0.0 0.28689146041870117 0.3799999952316284 0.0 0.0 0.0 1.0"/></transform><ref id="white"/></shape>
  <shape type="cube" id="large-box"><transform name="to_world"><matrix value="0.28490975499153137 0.0 0.09394913911819458 -0.33000001311302185 0.0 0.6100000143051147 0.0 -0.4000000059604645 -0.09394913911819458 0.0 0.28490975499153137 -0.2800000011920929 0.0 0.0 0.0 1.0"/></transform><ref id="white"/></shape>
</scene>
